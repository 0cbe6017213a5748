"""Temporally correlated (colored) Gaussian noise for exploration, as in Eberhard et al. 2023, "Pink noise is
all you need: colored noise exploration in deep reinforcement learning" (ICLR)."""

from __future__ import annotations

import numpy as np


def colored_noise(beta: float, steps: int, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """Sequences of ``steps`` unit-variance Gaussian samples whose power spectrum falls as ``1 / f^beta``, one
    per entry of ``shape``: an array ``shape + (steps,)``. ``beta = 0`` is white noise (independent steps), 1
    pink, 2 red (Brownian-like: slow drifts). Timmer and Koenig's method (the ``colorednoise`` package's):
    Gaussian Fourier coefficients scaled by ``f^(-beta / 2)``, the lowest frequency floored at ``1 / steps``,
    then normalized by the theoretical standard deviation."""
    if steps < 1:
        raise ValueError(f"colored noise needs at least one step per sequence, got steps={steps}")
    if steps == 1:  # one step has no spectrum: a plain Gaussian
        return rng.standard_normal(shape + (1,))
    f = np.fft.rfftfreq(steps)
    f[0] = 1.0 / steps
    scale = f ** (-beta / 2.0)
    w = scale[1:].copy()
    w[-1] *= (1 + steps % 2) / 2.0
    sigma = 2.0 * np.sqrt(np.sum(w ** 2)) / steps
    real = rng.standard_normal(shape + (f.size,)) * scale
    imag = rng.standard_normal(shape + (f.size,)) * scale
    if steps % 2 == 0:  # the Nyquist coefficient is real
        imag[..., -1] = 0.0
        real[..., -1] *= np.sqrt(2.0)
    imag[..., 0] = 0.0  # so is the mean's
    real[..., 0] *= np.sqrt(2.0)
    return np.fft.irfft(real + 1j * imag, n=steps, axis=-1) / sigma


class ColoredNoise:
    """One colored noise sequence per (slot, action dimension), restarted at each of the slot's episodes:
    ``sample()`` gives the next ``(slots, action_dim)`` step, ``reset(mask)`` starts the masked slots anew
    (a sequence is drawn when a slot starts or runs out of its ``steps``)."""

    def __init__(self, beta: float, steps: int, slots: int, action_dim: int, seed: int | None = None) -> None:
        self.beta, self.steps = beta, steps
        self.rng = np.random.default_rng(seed)
        self.buffer = np.zeros((slots, action_dim, steps))
        self.t = np.full(slots, steps)  # every slot draws its first sequence on the first sample

    def sample(self) -> np.ndarray:
        fresh = self.t >= self.steps
        if fresh.any():
            self.buffer[fresh] = colored_noise(self.beta, self.steps, (int(fresh.sum()), self.buffer.shape[1]),
                                               self.rng)
            self.t[fresh] = 0
        out = self.buffer[np.arange(len(self.t)), :, self.t]
        self.t += 1
        return out

    def reset(self, mask: np.ndarray) -> None:
        self.t[np.asarray(mask, dtype=bool)] = self.steps


class StateNoise:
    """State-dependent exploration noise (gSDE, Raffin et al. 2022, in its normalized form), one noise matrix
    per group of slots: ``eps_i = W_g^T phi_i / ||phi_i||`` for slot i of group g, ``phi_i`` the policy's last
    hidden layer less its running mean (so that the part every state shares, which would push all agents one
    way for a whole episode, is left out). For a fixed ``phi_i`` each entry of ``eps_i`` is a unit Gaussian, as
    SAC's own noise; but ``eps`` is a function of the state, held for a sequence of ``steps`` (a slot's
    episode), so an agent deviates from its policy the same way wherever it sees the same thing: a randomly
    perturbed policy. With ``group_size = N`` (one group per env copy) the agents of a copy share ``W``: they
    follow one perturbed shared policy, a joint deviation, where ``group_size = 1`` perturbs each agent
    alone. With ``centre="group"`` the features are taken less their mean over the slot's group instead (how
    what an agent sees differs from what its teammates see): the group's deviations then differ by agent and
    sum to zero before ``W`` (complementary moves, not one shared drift). ``sample(z)`` gives ``(slots,
    action_dim)``; ``reset(mask)`` redraws the matrices of the groups with a masked slot at their next
    sample."""

    def __init__(self, slots: int, group_size: int, latent_dim: int, action_dim: int, steps: int,
                 seed: int | None = None, momentum: float = 0.01, centre: str = "running") -> None:
        if group_size < 1 or slots % group_size:
            raise ValueError(f"{slots} slots are not a whole number of groups of {group_size}")
        if centre not in ("running", "group") or (centre == "group" and group_size == 1):
            raise ValueError(f"centre must be 'running' or 'group' (with groups of more than one slot), got "
                             f"{centre!r} with group_size={group_size}")
        self.group_size, self.steps, self.momentum, self.centre = group_size, steps, momentum, centre
        self.rng = np.random.default_rng(seed)
        self.weights = np.zeros((slots // group_size, latent_dim, action_dim))
        self.t = np.full(slots // group_size, steps)  # every group draws its first matrix on the first sample
        self.mean: np.ndarray | None = None  # the running mean of the features, set by the first sample

    def sample(self, z: np.ndarray) -> np.ndarray:
        if self.centre == "group":
            groups = z.reshape(-1, self.group_size, z.shape[1])
            phi = (groups - groups.mean(axis=1, keepdims=True)).reshape(z.shape)
        else:
            step_mean = z.mean(axis=0)
            self.mean = step_mean if self.mean is None else self.mean + self.momentum * (step_mean - self.mean)
            phi = z - self.mean
        fresh = self.t >= self.steps
        if fresh.any():
            self.weights[fresh] = self.rng.standard_normal((int(fresh.sum()),) + self.weights.shape[1:])
            self.t[fresh] = 0
        self.t += 1
        w = self.weights[np.arange(len(z)) // self.group_size]  # (slots, latent, action)
        norm = np.maximum(np.linalg.norm(phi, axis=1, keepdims=True), 1e-8)
        return np.einsum("sl,sla->sa", phi, w) / norm

    def reset(self, mask: np.ndarray) -> None:
        ended = np.asarray(mask, dtype=bool).reshape(-1, self.group_size).any(axis=1)
        self.t[ended] = self.steps
