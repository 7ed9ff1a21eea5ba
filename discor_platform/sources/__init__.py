"""Data sources: where the trainer's transitions come from.

``OnlineSource`` steps environments with the agent's behaviour policy (every deep-RL run
and the tabular sampled mode); ``ExactSource`` is exact-mode FQI's source, in which every
(s, a) of a known MDP is "in the buffer" and one trainer step is one FQI iteration.
Protocol: ``start()``, ``collect(agent, step) -> (env steps, transitions, episodes)``,
``state_dict()`` / ``load_state_dict()``, ``close()``."""
