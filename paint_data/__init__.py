"""paint-data: simulation, collection and training pipeline for PAINT cooperative transport."""

from paint_data.threads import reproducible_blas

reproducible_blas()  # before MKL's first call: torch results independent of --threads
