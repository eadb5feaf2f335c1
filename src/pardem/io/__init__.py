"""Output: collective parallel HDF5 frames, XDMF sidecar, checkpoint/restart."""
