"""The plant: the driving simulator, its roads, the model input space, the virtual
subjects who drive it, their runs, and the closed-loop controller interface
(thesis Chapter 2 and Appendix A).  Nothing here knows about the book's quick mode.
"""
