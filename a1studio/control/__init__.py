"""The force-based controllers: pure functions and small stateful pieces, no I/O."""
