"""The end-to-end pipeline (`make demo`): stages declared in a recipe, run once each, skipped when finished."""
