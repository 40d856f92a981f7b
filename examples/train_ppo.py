"""Train shared-parameter PPO on the env with the default recipe of an action mode.

    python examples/train_ppo.py --action-mode move --total-timesteps 2000000 --out runs/ppo

writes ``runs/ppo/model.zip`` (plus ``checkpoints/`` and ``tensorboard/``; rerunning resumes
from the latest checkpoint). Every ``Recipe`` field is an option (``--help``); the same
options drive ``ccpp train``. Load the result with ``baselines.learning.load_policy``.
"""

from baselines.commands import train_main

if __name__ == "__main__":
    raise SystemExit(train_main())
