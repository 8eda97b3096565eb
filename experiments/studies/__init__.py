"""Studies beyond the paper: multiverse, tuning map, yardsticks, disturbances, constraints,
causes; each writes its CSV in results/."""
