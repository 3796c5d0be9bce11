"""quadgym: a quadrotor reinforcement-learning gym."""
