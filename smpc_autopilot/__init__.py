"""Sample-based stochastic MPC autopilot (offline sampling, online QP with piqp) and LQMPC."""
