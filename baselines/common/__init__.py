"""What every algorithm shares: base class, buffers, collector, targets, exploration, evaluation, adapters."""
