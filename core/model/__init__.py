"""The data every part shares: captures, figures, marker sets, solutions."""
