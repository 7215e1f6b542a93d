"""`tune`: find controller settings that cut boom height error without rocking the chassis.

Pure modules, no ROS: `design` (search space from the controller's parameter specs, Latin
hypercube), `suites` (the terrain suites and their scores), `cache` (per-case results on disk),
`evaluate` (cached, chunked batch runs), `pareto` (front, table, plot), `optimise` (batched
Nelder-Mead from the best samples), `preset` (the ROS params file), `study` (the whole run),
`report` (markdown), `cli` (the `tune` executable).
"""
