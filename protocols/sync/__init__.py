"""Stage 2: synchronization layers that turn internal beliefs b_i into synchronized beliefs s_i."""
