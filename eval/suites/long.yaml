# Long suite: two-step tasks; the goal predicates are listed in the order they are achieved. Coordinates in
# metres: x to the right, y away from the agentview camera. Nothing starts where the drawer slides out.
name: long
max_steps: 520
scenes:
  kitchen:
    cabinet: {kind: cabinet, color: grey, pos: [-0.20, 0.20]}
    stove: {kind: stove, color: black, pos: [0.22, 0.16]}
    plate: {kind: plate, color: white, region: [0.03, 0.08, -0.05, 0.00]}
    mat: {kind: mat, color: green, region: [0.24, 0.30, -0.14, -0.08]}
    bowl: {kind: bowl, color: orange, region: [-0.32, -0.26, -0.22, -0.16], yaw: [-0.3, 0.3]}
    red_block: {kind: block, color: red, region: [-0.14, -0.08, -0.22, -0.15], yaw: [-0.4, 0.4]}
    blue_cylinder: {kind: cylinder, color: blue, region: [0.04, 0.10, -0.24, -0.18]}
  kitchen_open_drawer:
    cabinet: {kind: cabinet, color: grey, pos: [-0.20, 0.20], joint: 0.125}
    stove: {kind: stove, color: black, pos: [0.22, 0.16]}
    plate: {kind: plate, color: white, region: [0.03, 0.08, -0.05, 0.00]}
    red_block: {kind: block, color: red, region: [-0.14, -0.08, -0.22, -0.15], yaw: [-0.4, 0.4]}
    yellow_block: {kind: block, color: yellow, region: [0.06, 0.12, -0.24, -0.17], yaw: [-0.4, 0.4]}
  table:
    basket: {kind: basket, color: brown, pos: [0.20, 0.14]}
    plate: {kind: plate, color: white, region: [-0.26, -0.18, 0.08, 0.16]}
    bowl: {kind: bowl, color: orange, region: [-0.04, 0.04, 0.10, 0.18], yaw: [-0.3, 0.3]}
    red_block: {kind: block, color: red, region: [-0.28, -0.20, -0.20, -0.12], yaw: [-0.4, 0.4]}
    blue_block: {kind: block, color: blue, region: [-0.10, -0.02, -0.20, -0.12], yaw: [-0.4, 0.4]}
    yellow_block: {kind: block, color: yellow, region: [0.08, 0.16, -0.20, -0.12], yaw: [-0.4, 0.4]}
    green_cylinder: {kind: cylinder, color: green, region: [0.24, 0.30, -0.16, -0.08]}
tasks:
  - name: open_drawer_put_block_inside
    instruction: open the drawer and put the red block inside it
    paraphrases:
      - open the drawer and place the red block inside it
      - pull the drawer open, then put the red block in it
      - the drawer should be opened and the red cube put inside
    scene: kitchen
    goal:
      - Open(cabinet)
      - In(red_block, cabinet)
  - name: block_in_drawer_close
    instruction: put the red block in the open drawer and close it
    paraphrases:
      - place the red block in the open drawer and close the drawer
      - drop the red block into the open drawer, then shut it
      - the red cube goes in the open drawer, and then the drawer is closed
    scene: kitchen_open_drawer
    goal:
      - In(red_block, cabinet)
      - Close(cabinet)
  - name: stove_on_bowl_on_stove
    instruction: turn on the stove and put the bowl on it
    paraphrases:
      - switch on the stove and put the bowl on it
      - turn the stove on, then set the bowl on top of it
      - the stove should be lit and the bowl placed on it
    scene: kitchen
    goal:
      - TurnOn(stove)
      - On(bowl, stove)
  - name: block_on_plate_block_in_basket
    instruction: put the red block on the plate and the blue block in the basket
    paraphrases:
      - place the red block on the plate and the blue block in the basket
      - set the red block on the plate, then drop the blue block into the basket
      - the red cube goes on the plate and the blue cube in the basket
    scene: table
    goal:
      - On(red_block, plate)
      - In(blue_block, basket)
  - name: both_blocks_in_basket
    instruction: put both the red block and the yellow block in the basket
    paraphrases:
      - place both the red block and the yellow block in the basket
      - drop the red block and then the yellow block into the basket
      - the red cube and the yellow cube both go in the basket
    scene: table
    goal:
      - In(red_block, basket)
      - In(yellow_block, basket)
  - name: cylinder_in_bowl_bowl_on_plate
    instruction: put the green cylinder in the bowl and then put the bowl on the plate
    paraphrases:
      - place the green cylinder in the bowl and then place the bowl on the plate
      - drop the green cylinder into the bowl, then set the bowl on the plate
      - the green cylinder goes in the bowl, and the bowl then goes on the plate
    scene: table
    goal:
      - In(green_cylinder, bowl)
      - On(bowl, plate)
  - name: plate_to_mat_block_on_plate
    instruction: push the plate onto the green mat and put the red block on it
    paraphrases:
      - push the plate onto the green mat and place the red block on it
      - slide the plate onto the green mat, then set the red block on the plate
      - the plate should be pushed onto the green mat and the red cube put on it
    scene: kitchen
    goal:
      - On(plate, mat)
      - On(red_block, plate)
  - name: open_drawer_turn_on_stove
    instruction: open the drawer and turn on the stove
    paraphrases:
      - open the drawer and switch on the stove
      - pull the drawer open, then turn the stove on
      - the drawer should be opened and the stove lit
    scene: kitchen
    goal:
      - Open(cabinet)
      - TurnOn(stove)
  - name: cylinder_on_stove_block_in_bowl
    instruction: put the blue cylinder on the stove and the red block in the bowl
    paraphrases:
      - place the blue cylinder on the stove and the red block in the bowl
      - set the blue cylinder on the stove, then drop the red block into the bowl
      - the blue cylinder goes on the stove and the red cube in the bowl
    scene: kitchen
    goal:
      - On(blue_cylinder, stove)
      - In(red_block, bowl)
  - name: yellow_block_on_plate_close_drawer
    instruction: put the yellow block on the plate and close the drawer
    paraphrases:
      - place the yellow block on the plate and close the drawer
      - set the yellow block on the plate, then shut the drawer
      - the yellow cube goes on the plate and the drawer gets closed
    scene: kitchen_open_drawer
    goal:
      - On(yellow_block, plate)
      - Close(cabinet)
