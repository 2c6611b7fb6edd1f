"""Ceiling-tile installation (the first seed paper's task): a suspended grid, a tile, an arm on a lift."""
