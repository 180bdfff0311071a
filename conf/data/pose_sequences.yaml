# A folder of <name>.pose.csv + <name>.gestures.csv pairs (SPEC §8), optional manifest.csv (file,person).
root: null
