# Named scenarios of the drakegrasp cell (drakegrasp.cell.load_scenario(scenario_name=...)).
# Every field has a default (drakegrasp.cell.scenario.Scenario); a scenario names what it changes.

# part1, a stamped sheet part, in a fixed pose under the camera, grooved fingertips.
part1:
  part: part1
  pose: {x: 0.01, y: -0.005, yaw: 0.4}

# part2 at a random pose (seed 3).
part2-random:
  part: part2
  seed: 3

# part3, the cast housing, with plain fingertips (its default).
part3:
  part: part3
  pose: {x: -0.01, y: 0.01, yaw: -0.3}

# square-1 close under a small, fast camera (tests and tutorials).
square-1-small-camera:
  part: square-1
  pose: {x: 0.002, y: -0.001, yaw: 0.3}
  supersampling: 2
  palm_camera:
    width: 640
    height: 480
