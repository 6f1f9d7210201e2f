"""sim: everything that touches MuJoCo, files, video, MCAP, the wall clock and the CLI.

Importing ``sim`` imports nothing heavy; each command imports what it needs. The public
API, what a user of the package calls, is :mod:`sim.api`.
"""
