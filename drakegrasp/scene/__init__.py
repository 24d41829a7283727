"""The Drake world: models, scene builder and palm camera (see :mod:`drakegrasp.scene.cell`)."""
