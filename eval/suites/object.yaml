# Object suite: one layout (ten objects in two rows in front of a basket); the object to put in the basket
# changes from task to task. Coordinates in metres: x to the right, y away from the agentview camera.
name: object
max_steps: 280
scenes:
  shelf_of_ten:
    basket: {kind: basket, pos: [0.0, 0.16]}
    red_block: {kind: block, color: red, region: [-0.30, -0.26, -0.21, -0.17], yaw: [-0.4, 0.4]}
    green_cylinder: {kind: cylinder, color: green, region: [-0.16, -0.12, -0.21, -0.17]}
    blue_block: {kind: block, color: blue, region: [-0.02, 0.02, -0.21, -0.17], yaw: [-0.4, 0.4]}
    yellow_cylinder: {kind: cylinder, color: yellow, region: [0.12, 0.16, -0.21, -0.17]}
    purple_block: {kind: block, color: purple, region: [0.26, 0.30, -0.21, -0.17], yaw: [-0.4, 0.4]}
    pink_cylinder: {kind: cylinder, color: pink, region: [-0.30, -0.26, -0.06, -0.02]}
    yellow_block: {kind: block, color: yellow, region: [-0.16, -0.12, -0.06, -0.02], yaw: [-0.4, 0.4]}
    bowl: {kind: bowl, color: orange, region: [-0.02, 0.02, -0.06, -0.02], yaw: [-0.3, 0.3]}
    red_cylinder: {kind: cylinder, color: red, region: [0.12, 0.16, -0.06, -0.02]}
    green_block: {kind: block, color: green, region: [0.26, 0.30, -0.06, -0.02], yaw: [-0.4, 0.4]}
tasks:
  - name: red_block
    instruction: put the red block in the basket
    paraphrases:
      - place the red block in the basket
      - drop the red block into the basket
      - the red cube goes in the basket
    scene: shelf_of_ten
    goal:
      - In(red_block, basket)
  - name: green_cylinder
    instruction: put the green cylinder in the basket
    paraphrases:
      - place the green cylinder in the basket
      - drop the green cylinder into the basket
      - the green cylinder goes in the basket
    scene: shelf_of_ten
    goal:
      - In(green_cylinder, basket)
  - name: blue_block
    instruction: put the blue block in the basket
    paraphrases:
      - place the blue block in the basket
      - drop the blue block into the basket
      - the blue cube goes in the basket
    scene: shelf_of_ten
    goal:
      - In(blue_block, basket)
  - name: yellow_cylinder
    instruction: put the yellow cylinder in the basket
    paraphrases:
      - place the yellow cylinder in the basket
      - drop the yellow cylinder into the basket
      - the yellow cylinder goes in the basket
    scene: shelf_of_ten
    goal:
      - In(yellow_cylinder, basket)
  - name: purple_block
    instruction: put the purple block in the basket
    paraphrases:
      - place the purple block in the basket
      - drop the purple block into the basket
      - the purple cube goes in the basket
    scene: shelf_of_ten
    goal:
      - In(purple_block, basket)
  - name: pink_cylinder
    instruction: put the pink cylinder in the basket
    paraphrases:
      - place the pink cylinder in the basket
      - drop the pink cylinder into the basket
      - the pink cylinder goes in the basket
    scene: shelf_of_ten
    goal:
      - In(pink_cylinder, basket)
  - name: yellow_block
    instruction: put the yellow block in the basket
    paraphrases:
      - place the yellow block in the basket
      - drop the yellow block into the basket
      - the yellow cube goes in the basket
    scene: shelf_of_ten
    goal:
      - In(yellow_block, basket)
  - name: bowl
    instruction: put the orange bowl in the basket
    paraphrases:
      - place the orange bowl in the basket
      - lift the orange bowl into the basket
      - the orange bowl goes in the basket
    scene: shelf_of_ten
    goal:
      - In(bowl, basket)
  - name: red_cylinder
    instruction: put the red cylinder in the basket
    paraphrases:
      - place the red cylinder in the basket
      - drop the red cylinder into the basket
      - the red cylinder goes in the basket
    scene: shelf_of_ten
    goal:
      - In(red_cylinder, basket)
  - name: green_block
    instruction: put the green block in the basket
    paraphrases:
      - place the green block in the basket
      - drop the green block into the basket
      - the green cube goes in the basket
    scene: shelf_of_ten
    goal:
      - In(green_block, basket)
