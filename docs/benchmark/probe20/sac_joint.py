"""Probe: SB3 SAC whose replay batches are joint, like MAGAC's: batch_size // N (time, copy) rows with all
N agents of each, instead of batch_size independent (time, agent slot) rows; N = 10 (cover-10).
Everything else is `sb3-magac train ...`: the argv after the script name, e.g.
`python sac_joint.py train --algo sac --env cover-10 ...`."""
import sys

import numpy as np
from stable_baselines3.common import buffers
from stable_baselines3.common.type_aliases import ReplayBufferSamples

N = 10


def _get_samples(self, batch_inds, env=None):
    t = batch_inds[: max(len(batch_inds) // N, 1)]
    copies = np.random.randint(0, self.n_envs // N, size=len(t))
    b = np.repeat(t, N)
    e = (copies[:, None] * N + np.arange(N)).reshape(-1)
    data = (self.observations[b, e, :], self.actions[b, e, :], self.next_observations[b, e, :],
            (self.dones[b, e] * (1 - self.timeouts[b, e])).reshape(-1, 1), self.rewards[b, e].reshape(-1, 1))
    return ReplayBufferSamples(*tuple(map(self.to_torch, data)))


buffers.ReplayBuffer._get_samples = _get_samples
from sb3_magac.cli import main  # noqa: E402

sys.exit(main(sys.argv[1:]))
