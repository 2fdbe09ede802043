"""Gymnasium and PettingZoo fronts over the same Match core."""
