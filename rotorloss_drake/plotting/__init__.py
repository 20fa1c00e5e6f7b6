"""Matplotlib figures of the paper (Agg backend); no algorithm lives here."""
