"""SuperSuit + Stable-Baselines3 PPO train on the env in both action modes (smoke test)."""

from __future__ import annotations

import numpy as np
import pytest

import ccpp_env

ss = pytest.importorskip("supersuit")
sb3 = pytest.importorskip("stable_baselines3")


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_ppo_trains_through_supersuit(mode):
    env = ccpp_env.parallel_env(
        map_name="d", n_agents=4, action_mode=mode, max_cycles=200, flat_observation=True
    )
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = ss.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="stable_baselines3")
    sb3.common.utils.set_random_seed(0)  # SuperSuit's vector env has no seed()
    model = sb3.PPO("MlpPolicy", vec, n_steps=64, batch_size=128, n_epochs=1, device="cpu")
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=512)
    assert model.num_timesteps >= 512
    changed = any(
        not np.allclose(a.numpy(), b.detach().numpy())
        for a, b in zip(before, model.policy.parameters(), strict=True)
    )
    assert changed  # the update really ran
    actions, _ = model.predict(vec.reset())
    assert actions.shape == (8,) and ((0 <= actions) & (actions < 7)).all()
    vec.close()
