"""Training: PPO with fixed and adaptive reverse curricula, tests, and run directories."""
