"""Collision-free arm angles: collision scenes (the arm's capsules or a URDF's geometry, the
satellite's body, obstacles), closed-form distances, speed bounds in the arm angle and the
certified collision-free sets (docs/collision.md)."""
