"""Inner-loop (attitude) controllers of the compiled engine; :mod:`.registry` lists them."""
