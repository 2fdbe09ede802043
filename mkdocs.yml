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
  - Environments: envs.md
  - Estimators and benchmark: estimators.md
  - Game logs (rcg) and real games: rcg.md
  - Physics against real games: physics.md
  - Hearing: hear.md
  - Say messages: say_messages.md
  - Learning where to look: view.md
  - Benchmarks: benchmarks.md
  - Testing and mutation score: testing.md
