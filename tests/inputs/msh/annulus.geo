// An annulus 0.4 < r < 1 for tests/unit/test_loop_gmsh.c: curves "outer" and "inner".
h = 0.12;
Point(1) = {0, 0, 0, h};
Point(2) = {1, 0, 0, h};
Point(3) = {-1, 0, 0, h};
Point(4) = {0.4, 0, 0, h};
Point(5) = {-0.4, 0, 0, h};
Circle(1) = {2, 1, 3};
Circle(2) = {3, 1, 2};
Circle(3) = {4, 1, 5};
Circle(4) = {5, 1, 4};
Curve Loop(1) = {1, 2};
Curve Loop(2) = {3, 4};
Plane Surface(1) = {1, 2};
Physical Curve("outer") = {1, 2};
Physical Curve("inner") = {3, 4};
Physical Surface("sheet") = {1};
