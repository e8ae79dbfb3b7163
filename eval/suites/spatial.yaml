# Spatial suite: the same objects and the same goal (a red block on the plate) in every task; which of the two
# identical red blocks is meant depends on the layout. Coordinates in metres: x to the right and y away from the
# agentview camera; regions are [x0, x1, y0, y1] of an object's centre, yaw ranges in radians.
name: spatial
max_steps: 220
scenes:
  between_plate_and_bowl:
    plate: {kind: plate, region: [-0.30, -0.24, 0.00, 0.08]}
    bowl: {kind: bowl, region: [0.20, 0.26, 0.00, 0.08]}
    red_block_a: {kind: block, color: red, region: [-0.04, 0.04, 0.00, 0.08], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [0.10, 0.22, -0.20, -0.14], yaw: [-0.4, 0.4]}
    cylinder: {kind: cylinder, color: green, region: [-0.10, 0.00, 0.16, 0.22]}
  next_to_bowl:
    bowl: {kind: bowl, region: [0.10, 0.16, 0.08, 0.14]}
    red_block_a: {kind: block, color: red, region: [0.22, 0.26, 0.06, 0.16], yaw: [-0.4, 0.4]}
    plate: {kind: plate, region: [-0.28, -0.20, 0.02, 0.10]}
    red_block_b: {kind: block, color: red, region: [-0.08, 0.02, -0.20, -0.12], yaw: [-0.4, 0.4]}
    cylinder: {kind: cylinder, color: green, region: [-0.30, -0.22, -0.20, -0.12]}
  left_side:
    red_block_a: {kind: block, color: red, region: [-0.32, -0.26, -0.10, 0.10], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [0.24, 0.30, -0.10, 0.10], yaw: [-0.4, 0.4]}
    plate: {kind: plate, region: [-0.06, 0.06, 0.10, 0.16]}
    bowl: {kind: bowl, region: [0.04, 0.12, -0.18, -0.12]}
    cylinder: {kind: cylinder, color: green, region: [-0.12, -0.04, -0.18, -0.10]}
  front_of_plate:
    plate: {kind: plate, region: [-0.04, 0.04, 0.10, 0.16]}
    red_block_a: {kind: block, color: red, region: [-0.04, 0.04, -0.06, -0.01], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [0.22, 0.30, 0.12, 0.20], yaw: [-0.4, 0.4]}
    bowl: {kind: bowl, region: [-0.30, -0.22, 0.10, 0.18]}
    cylinder: {kind: cylinder, color: green, region: [0.18, 0.26, -0.18, -0.10]}
  front_of_table:
    red_block_a: {kind: block, color: red, region: [-0.12, 0.12, -0.22, -0.17], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [-0.12, 0.12, 0.16, 0.22], yaw: [-0.4, 0.4]}
    plate: {kind: plate, region: [0.20, 0.28, 0.00, 0.08]}
    bowl: {kind: bowl, region: [-0.28, -0.20, 0.00, 0.08]}
    cylinder: {kind: cylinder, color: green, region: [-0.04, 0.04, -0.04, 0.04]}
  behind_bowl:
    bowl: {kind: bowl, region: [0.10, 0.18, -0.10, -0.04]}
    red_block_a: {kind: block, color: red, region: [0.10, 0.18, 0.06, 0.12], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [-0.14, -0.06, -0.18, -0.12], yaw: [-0.4, 0.4]}
    plate: {kind: plate, region: [-0.26, -0.20, 0.06, 0.14]}
    cylinder: {kind: cylinder, color: green, region: [0.26, 0.32, -0.16, -0.08]}
  beside_cylinder:
    cylinder: {kind: cylinder, color: green, region: [-0.22, -0.16, -0.10, -0.02]}
    red_block_a: {kind: block, color: red, region: [-0.10, -0.06, -0.10, -0.02], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [0.16, 0.24, 0.10, 0.18], yaw: [-0.4, 0.4]}
    plate: {kind: plate, region: [0.16, 0.24, -0.16, -0.08]}
    bowl: {kind: bowl, region: [-0.22, -0.14, 0.10, 0.18]}
  right_edge:
    red_block_a: {kind: block, color: red, region: [0.30, 0.34, -0.12, 0.12], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [-0.06, 0.06, -0.12, 0.04], yaw: [-0.4, 0.4]}
    plate: {kind: plate, region: [-0.26, -0.18, -0.06, 0.06]}
    bowl: {kind: bowl, region: [0.06, 0.16, 0.14, 0.20]}
    cylinder: {kind: cylinder, color: green, region: [0.10, 0.18, -0.20, -0.14]}
  back_of_table:
    red_block_a: {kind: block, color: red, region: [-0.10, 0.10, 0.18, 0.23], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [-0.10, 0.10, -0.14, -0.06], yaw: [-0.4, 0.4]}
    plate: {kind: plate, region: [-0.30, -0.22, -0.04, 0.04]}
    bowl: {kind: bowl, region: [0.22, 0.30, -0.04, 0.04]}
    cylinder: {kind: cylinder, color: green, region: [0.02, 0.10, 0.02, 0.08]}
  right_of_plate:
    plate: {kind: plate, region: [-0.06, 0.02, -0.04, 0.04]}
    red_block_a: {kind: block, color: red, region: [0.10, 0.14, -0.04, 0.04], yaw: [-0.4, 0.4]}
    red_block_b: {kind: block, color: red, region: [-0.20, -0.14, -0.04, 0.04], yaw: [-0.4, 0.4]}
    bowl: {kind: bowl, region: [0.20, 0.28, 0.10, 0.18]}
    cylinder: {kind: cylinder, color: green, region: [-0.28, -0.20, 0.12, 0.20]}
tasks:
  - name: between_plate_and_bowl
    instruction: pick up the red block between the plate and the bowl and place it on the plate
    paraphrases:
      - pick up the red block that is between the plate and the bowl and put it on the plate
      - take the red block lying between the bowl and the plate and set it down on the plate
      - the red cube between the plate and the bowl goes onto the plate
    scene: between_plate_and_bowl
    goal:
      - On(red_block_a, plate)
  - name: next_to_bowl
    instruction: pick up the red block next to the bowl and place it on the plate
    paraphrases:
      - pick up the red block beside the bowl and put it on the plate
      - take the red block that sits next to the bowl and set it on the plate
      - move the red cube right by the bowl onto the plate
    scene: next_to_bowl
    goal:
      - On(red_block_a, plate)
  - name: left_side
    instruction: pick up the red block on the left side of the table and place it on the plate
    paraphrases:
      - pick up the red block on the table's left side and put it on the plate
      - take the red block at the left of the table and set it down on the plate
      - the red cube on the left half of the table goes onto the plate
    scene: left_side
    goal:
      - On(red_block_a, plate)
  - name: front_of_plate
    instruction: pick up the red block in front of the plate and place it on the plate
    paraphrases:
      - pick up the red block that is in front of the plate and put it on the plate
      - take the red block just in front of the plate and set it on the plate
      - move the red cube sitting in front of the plate onto the plate
    scene: front_of_plate
    goal:
      - On(red_block_a, plate)
  - name: front_of_table
    instruction: pick up the red block at the front of the table and place it on the plate
    paraphrases:
      - pick up the red block near the front of the table and put it on the plate
      - take the red block at the front edge of the table and set it on the plate
      - the red cube closest to the front of the table goes onto the plate
    scene: front_of_table
    goal:
      - On(red_block_a, plate)
  - name: behind_bowl
    instruction: pick up the red block behind the bowl and place it on the plate
    paraphrases:
      - pick up the red block that is behind the bowl and put it on the plate
      - take the red block sitting behind the bowl and set it down on the plate
      - move the red cube located behind the bowl onto the plate
    scene: behind_bowl
    goal:
      - On(red_block_a, plate)
  - name: beside_cylinder
    instruction: pick up the red block beside the green cylinder and place it on the plate
    paraphrases:
      - pick up the red block next to the green cylinder and put it on the plate
      - take the red block that sits beside the green cylinder and set it on the plate
      - the red cube by the green cylinder goes onto the plate
    scene: beside_cylinder
    goal:
      - On(red_block_a, plate)
  - name: right_edge
    instruction: pick up the red block at the right edge of the table and place it on the plate
    paraphrases:
      - pick up the red block on the right edge of the table and put it on the plate
      - take the red block at the table's right edge and set it down on the plate
      - move the red cube at the far right edge of the table onto the plate
    scene: right_edge
    goal:
      - On(red_block_a, plate)
  - name: back_of_table
    instruction: pick up the red block at the back of the table and place it on the plate
    paraphrases:
      - pick up the red block near the back of the table and put it on the plate
      - take the red block at the back of the table and set it on the plate
      - the red cube farthest back on the table goes onto the plate
    scene: back_of_table
    goal:
      - On(red_block_a, plate)
  - name: right_of_plate
    instruction: pick up the red block to the right of the plate and place it on the plate
    paraphrases:
      - pick up the red block on the right of the plate and put it on the plate
      - take the red block just to the right of the plate and set it on the plate
      - move the red cube sitting right of the plate onto the plate
    scene: right_of_plate
    goal:
      - On(red_block_a, plate)
