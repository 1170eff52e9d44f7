"""insect_sim: the body + wing dynamics (:mod:`.dynamics`, pure) and the ROS ring around the two
libraries: graph contract and process start-up (:mod:`.graph`), the nodes (:mod:`.nodes`), MCAP
recording (:mod:`.recording`), the insect-hover command (:mod:`.cli`) and benchmarks
(:mod:`.bench`). See docs/ARCHITECTURE.md."""
