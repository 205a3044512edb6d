# Thin executables, one per stage.
