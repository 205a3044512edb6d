!----------------------------------------------------------------------
!   ab : the A --> B reaction (AUTO-07p demo `ab`, unchanged equations)
!        x1' = -x1 + D(1-x1)exp(x2)
!        x2' = -x2 + D*B*(1-x1)exp(x2) - beta*x2
!   PAR(1)=D, PAR(2)=B, PAR(3)=beta.
!   B is set at run time through PAR={2: B} in the constants file
!   (overrides the STPNT value), so one executable serves all B.
!----------------------------------------------------------------------
      SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
      IMPLICIT NONE
      INTEGER NDIM, IJAC, ICP(*)
      DOUBLE PRECISION U(NDIM), PAR(*), F(NDIM), DFDU(*), DFDP(*)
      DOUBLE PRECISION U1,U2,E
       U1=U(1)
       U2=U(2)
       E=EXP(U2)
       F(1)=-U1 + PAR(1)*(1-U1)*E
       F(2)=-U2 + PAR(1)*PAR(2)*(1-U1)*E - PAR(3)*U2
      END SUBROUTINE FUNC

      SUBROUTINE STPNT(NDIM,U,PAR,T)
      IMPLICIT NONE
      INTEGER NDIM
      DOUBLE PRECISION U(NDIM), PAR(*), T
       PAR(1)=0.d0
       PAR(2)=14.d0
       PAR(3)=3.d0
       U(1)=0.d0
       U(2)=0.d0
      END SUBROUTINE STPNT

      SUBROUTINE BCND
      END SUBROUTINE BCND
      SUBROUTINE ICND
      END SUBROUTINE ICND
      SUBROUTINE FOPT
      END SUBROUTINE FOPT
      SUBROUTINE PVLS
      END SUBROUTINE PVLS
