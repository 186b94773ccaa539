"""armangle.arm."""
