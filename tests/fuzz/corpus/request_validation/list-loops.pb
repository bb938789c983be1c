
bravo€‰z 2*42