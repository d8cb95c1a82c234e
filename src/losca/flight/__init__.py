"""Flight: the one way in — law and sensor registries, lowering, the batch, single runs, the reference."""
