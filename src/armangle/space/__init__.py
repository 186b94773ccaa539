"""armangle.space."""
