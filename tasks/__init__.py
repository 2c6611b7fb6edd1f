"""Task plugins that ship with skillforge, one folder each."""
