"""The paper's agents: target strategies, GPG, energy saving and AMTDS(/ESC), in numba."""
