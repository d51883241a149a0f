"""The robots' and the stick's dimensions as plain data (numpy only, no MuJoCo): the one source
that the simulated models (``envs.models``) build from and the planner (``planning``) plans with,
so the planner's model is the stage's model without the planner importing the stage."""
