"""Evaluators: ``evaluate(agent, step) -> rows`` for eval.csv, ``last_return``, and a
``state_dict`` for checkpoints. Episodes by default; exact (or Monte-Carlo) evaluation
against the model for the tabular MDPs."""
