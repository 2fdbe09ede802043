"""ss2d-vision: the RoboCup SS2D visual sensor, field and envs."""
