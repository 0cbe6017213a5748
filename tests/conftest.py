"""Test setup: headless pygame for the rgb_array render tests, and one torch thread per test process
(``make test`` runs one pytest-xdist process per CPU; these small networks are fastest on one thread)."""

import os

import torch as th

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
th.set_num_threads(1)
