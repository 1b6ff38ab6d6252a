"""asyncrl.vector.make: num_envs envs stepped by C++ threads (Gymnasium 1.x VectorEnv API)."""
