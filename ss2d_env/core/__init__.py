"""The simulation core: parameters, field, referee, sensor, tracker, teams (no gym imports)."""
