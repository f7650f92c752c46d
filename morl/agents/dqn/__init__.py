"""The DQN family: one off-policy learner core (BasicDQN, DQN, prioritized, double, dueling,
n-step and vector-valued DQN) with its multi-policy options (Envelope, GPI-LS), its hand-written
step and its population training."""
