# Each task of eval/suites/*.yaml lists paraphrases of its instruction that keep its meaning, ordered from the
# closest rewording to the most distant one; level L gives the policy paraphrase L - 1. The paraphrases are data,
# never generated at run time, and a spatial task's paraphrase still names the relation that picks out its block.
description: paraphrases of the task instruction (from the suite data)
levels:
  1: {paraphrase: 0}
  2: {paraphrase: 1}
  3: {paraphrase: 2}
