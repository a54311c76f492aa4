"""What is made of volumes: metrics against a reference, and figures.
"""
