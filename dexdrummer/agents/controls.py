"""What a policy's action is (``agent.control``), known without torch so that a config is checked
before the learning framework is imported: a residual on the planner's nominal, the whole action
from scratch, or the planner alone."""

CONTROLS = ("residual", "scratch", "planner_only")
