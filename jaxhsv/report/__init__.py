"""Report generation for `jaxhsv reproduce` (depends on everything; nothing depends on it)."""
