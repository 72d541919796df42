"""The ball: the foot-ball impulse, the ball's flight, and the foot-ball signed distance.

Modules: ``impulse`` (BallModel, impulse: the launch velocity from the foot's
motion at the contact), ``mobility`` (the robot's point mobility, rigid and with
the joint servos acting during the contact), ``flight`` (rolling and ballistic
paths and their inverses), ``sdf`` (sole box vs sphere signed distance with
exact derivatives), ``predict`` (a plan's predicted contact and ball path).
Importing this package is cheap; pydrake and scipy load inside the functions.
"""
