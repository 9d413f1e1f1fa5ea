"""Learning the high-level switching policy (paper Sections IV-B, V-A; docs/architecture.md,
"Learning").

``common/`` holds what is not specific to one algorithm (the transition data set, the
spaces-only environment stub, checkpoints, determinism, logging, epoch callbacks), ``dqn/``
the dueling double DQN built on Stable-Baselines3 and its offline training loop — the same
split as ``stable_baselines3.common`` versus ``stable_baselines3.dqn``. ``data/`` makes the
offline data set (random episodes from valid random starts, parallel workers, resumable
shards; ``from reactdsl.learn.data import generate, load_dataset``).
"""
