#include "eigenquad/result.hpp"

namespace eigenquad {

const char* errorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::Ok: return "ok";
    case ErrorCode::Io: return "io";
    case ErrorCode::UnknownFormat: return "unknownFormat";
    case ErrorCode::Empty: return "empty";
    case ErrorCode::Truncated: return "truncated";
    case ErrorCode::BadHeader: return "badHeader";
    case ErrorCode::BadCount: return "badCount";
    case ErrorCode::BadNumber: return "badNumber";
    case ErrorCode::NonFiniteCoordinate: return "nonFiniteCoordinate";
    case ErrorCode::IndexOutOfRange: return "indexOutOfRange";
    case ErrorCode::BadFace: return "badFace";
    case ErrorCode::TooLarge: return "tooLarge";
    case ErrorCode::NotClosed: return "notClosed";
    case ErrorCode::NonManifold: return "nonManifold";
    case ErrorCode::NotOriented: return "notOriented";
    case ErrorCode::InvalidArgument: return "invalidArgument";
    case ErrorCode::Unsupported: return "unsupported";
    case ErrorCode::Cancelled: return "cancelled";
    case ErrorCode::NumericalFailure: return "numericalFailure";
    case ErrorCode::Internal: return "internal";
  }
  return "internal";
}

}  // namespace eigenquad
