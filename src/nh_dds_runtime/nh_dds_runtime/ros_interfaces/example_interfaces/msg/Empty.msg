# If you want to test with this that's fine, but if you are deploying
# it into a system you should create a semantically meaningful message type.
