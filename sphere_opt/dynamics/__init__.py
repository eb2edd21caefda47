"""Integrators: CVODES and the compiled, batched RK4 rollouts."""
