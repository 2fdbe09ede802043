"""Reading and writing files: atomic writes (data sets and game logs come with later issues)."""
