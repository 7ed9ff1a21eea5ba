"""Data sources: where the trainer's transitions come from.

``OnlineSource`` steps environments with the agent's behaviour policy (every deep-RL run
and the tabular sampled mode). Exact-mode FQI collects nothing: exact_fqi.py.
Protocol: ``start()``, ``collect(agent, step) -> (env steps, transitions, episodes)``,
``state_dict()`` / ``load_state_dict()``, ``close()``."""
