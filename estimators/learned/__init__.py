"""Learned estimators (torch): CYRUS DNN and LSTM, and the joint set transformer."""
