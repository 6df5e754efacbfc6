"""Where an episode begins: episode draws, the curriculum start builders (reference, stand point,
holding, grip) and their stability check."""
