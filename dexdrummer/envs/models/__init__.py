"""The stage's procedural MJCF models: arms, hands, sticks, the kit and the arena (dm_control mjcf)."""
