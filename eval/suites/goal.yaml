# Goal suite: one kitchen scene (cabinet with a drawer, stove with a knob, plate, bowl, block, cylinder and a
# green mat); the goal changes from task to task. Coordinates in metres: x to the right, y away from the
# agentview camera. Nothing starts where the drawer slides out.
name: goal
max_steps: 300
scenes:
  kitchen:
    cabinet: {kind: cabinet, color: grey, pos: [-0.20, 0.20]}
    stove: {kind: stove, color: black, pos: [0.22, 0.16]}
    plate: {kind: plate, color: white, region: [0.03, 0.08, -0.05, 0.00]}
    mat: {kind: mat, color: green, region: [0.24, 0.30, -0.14, -0.08]}
    bowl: {kind: bowl, color: orange, region: [-0.32, -0.26, -0.22, -0.16], yaw: [-0.3, 0.3]}
    red_block: {kind: block, color: red, region: [-0.14, -0.08, -0.22, -0.15], yaw: [-0.4, 0.4]}
    blue_cylinder: {kind: cylinder, color: blue, region: [0.04, 0.10, -0.24, -0.18]}
tasks:
  - name: open_drawer
    instruction: open the drawer of the cabinet
    paraphrases:
      - open the cabinet drawer
      - pull the cabinet's drawer open
      - slide the drawer of the cabinet out
    scene: kitchen
    goal:
      - Open(cabinet)
  - name: block_in_bowl
    instruction: put the red block in the bowl
    paraphrases:
      - place the red block in the bowl
      - drop the red block into the bowl
      - the red cube goes in the bowl
    scene: kitchen
    goal:
      - In(red_block, bowl)
  - name: block_on_plate
    instruction: put the red block on the plate
    paraphrases:
      - place the red block on the plate
      - set the red block down on the plate
      - the red cube goes on the plate
    scene: kitchen
    goal:
      - On(red_block, plate)
  - name: turn_on_stove
    instruction: turn on the stove
    paraphrases:
      - switch on the stove
      - turn the stove on
      - turn the stove's knob to light it
    scene: kitchen
    goal:
      - TurnOn(stove)
  - name: bowl_on_stove
    instruction: put the bowl on the stove
    paraphrases:
      - place the bowl on the stove
      - set the bowl down on top of the stove
      - the bowl goes onto the stove
    scene: kitchen
    goal:
      - On(bowl, stove)
  - name: push_plate_to_mat
    instruction: push the plate onto the green mat
    paraphrases:
      - push the plate so it ends up on the green mat
      - slide the plate onto the green mat
      - shove the plate over onto the green mat
    scene: kitchen
    goal:
      - On(plate, mat)
  - name: cylinder_on_plate
    instruction: put the blue cylinder on the plate
    paraphrases:
      - place the blue cylinder on the plate
      - set the blue cylinder down on the plate
      - the blue cylinder goes on the plate
    scene: kitchen
    goal:
      - On(blue_cylinder, plate)
  - name: bowl_on_plate
    instruction: put the bowl on the plate
    paraphrases:
      - place the bowl on the plate
      - set the bowl down on the plate
      - the bowl goes onto the plate
    scene: kitchen
    goal:
      - On(bowl, plate)
  - name: block_on_cabinet
    instruction: put the red block on top of the cabinet
    paraphrases:
      - place the red block on top of the cabinet
      - set the red block down on the cabinet's top
      - the red cube goes on top of the cabinet
    scene: kitchen
    goal:
      - On(red_block, cabinet)
  - name: cylinder_in_bowl
    instruction: put the blue cylinder in the bowl
    paraphrases:
      - place the blue cylinder in the bowl
      - drop the blue cylinder into the bowl
      - the blue cylinder goes in the bowl
    scene: kitchen
    goal:
      - In(blue_cylinder, bowl)
