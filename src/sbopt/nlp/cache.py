"""Placeholder replaced below."""
def disable():
    pass
