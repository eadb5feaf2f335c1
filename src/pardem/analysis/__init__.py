"""Analysis of beds: packing fraction, coordination, energy."""
