pub fn fit_points() {} pub struct Gain; pub struct Method; pub struct PointsFit; pub struct PointsOptions;
