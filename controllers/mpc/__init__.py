"""The model-predictive damper controllers: the ideal/mr MPC and the test bed's."""
