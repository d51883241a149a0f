"""Tensordict keys shared by the stage and the transforms that talk to it (no heavy imports)."""

CONTACT_SWITCH_KEY = "stick_kit_contact"
"""An optional input to the stage: whether sticks and kit collide this step (the contact curriculum)."""
