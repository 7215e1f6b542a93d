"""The study's simulation experiments (`experiment`, in cli): one module per experiment
(wing_trigger, styles, timing, constant_current, ramp, skyhook), each with its ID, NAME,
TITLE and run(ctx, doc); what they share in common; the batch vs node graph check in graph.
Their fixed text is in docs/experiments.md."""
