(define (domain lights)
  (:requirements :typing)
  (:types light)
  (:predicates (on ?l - light))
  (:action switch
    :parameters (?l - light)
    :precondition (not (on ?l ?l))
    :effect (on ?l)))
