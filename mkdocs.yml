site_name: ss2d-vision
theme:
  name: material
nav:
  - Home: index.md
  - Install: install.md
  - Architecture and layout: layout.md
  - Visual sensor: sensor.md
  - Tracker: tracker.md
  - Field and teams: field.md
  - How the scripted players look: looking.md
  - Environments: envs.md
  - Estimators and benchmark: estimators.md
  - From simulated to real games (styles, sim-to-real): sim2real.md
  - Game logs (rcg) and real games: rcg.md
  - Physics (rcssserver 19) and check-physics: physics.md
  - Game statistics and calibration: game_stats.md
  - Hearing: hear.md
  - Say messages: say_messages.md
  - Learning where to look: view.md
  - Benchmarks: benchmarks.md
  - Testing and mutation score: testing.md
