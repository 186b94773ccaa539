"""armangle.paths."""
