"""The mathematics: fits, frames, the skeleton solve, rotations, retargeting."""
