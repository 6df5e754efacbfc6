"""Where an episode begins: episode draws, the curriculum start builders (reference, stand point,
holding) and their stability check."""
