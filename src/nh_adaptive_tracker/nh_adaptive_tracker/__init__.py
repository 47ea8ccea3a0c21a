"""Model-free adaptive velocity tracker (Colbaugh-Barany-Glass law 12): publishes effort commands.
"""
