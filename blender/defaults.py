"""The one default of each option that both an operator and the panel's settings offer."""

REPLACE_FIGURE = False      # adding a figure keeps the scene's others
HEIGHT = 0.0                # metres: a figure or capture scaled to this height; 0 keeps it as stored
TAYLOR_START = 1            # scene frames of a Taylor window
TAYLOR_END = 60
TAYLOR_ORDER = 3            # the expansion's order
TAYLOR_MAX_ORDER = 10
TAYLOR_WINDOW = 0.5         # seconds per window over a whole take
TAYLOR_TOLERANCE = 1.0      # degrees a whole-take window may miss the bake by before it is halved: 1 mm of
                            # marker noise over the 5-10 cm between a segment's markers turns it 0.5-1 degree,
                            # so a tighter fit would follow the noise
