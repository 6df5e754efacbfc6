"""Pure, vectorised task terms (SPEC §4–§6): observations, rewards, terminations, stage metrics,
the compiled kernel that fuses them, and the numpy reference composition the tests hold it to."""
